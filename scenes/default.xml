<scene fps="30" duration="10">
  <figure height="1.75"/>
  <walk velocity="1.3"/>
  <camera view="side" follow="true"/>
  <image width="640" height="480" background="#f4f1ea"/>
  <look shading="gradient" ground="grid" shadow="true" footprints="true"/>
  <overlay trail="1.5" label="true" phase-strip="true"/>
</scene>
