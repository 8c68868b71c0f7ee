<!-- Down a flight of six 17 cm × 28 cm steps. -->
<scene fps="30" duration="7">
  <figure height="1.75"/>
  <walk velocity="1.0"/>
  <ground>
    <stairs riser="0.17" tread="0.28" count="6" start="2.5" direction="down"/>
  </ground>
  <camera view="side" follow="true"/>
  <image width="320" height="240" background="#ffffff"/>
  <look ground="grid" shadow="true" footprints="true"/>
</scene>
