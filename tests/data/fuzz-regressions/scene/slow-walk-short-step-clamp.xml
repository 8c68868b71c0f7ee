<scene fps="31" duration="11">
  <figure height="1.71"/>
  <walk velocity=".01"/>
xmlnsmeray="1.3"/>
xmlnsmera"11llo followea"/>
</scene>
