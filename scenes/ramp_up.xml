<!-- Up a 6° ramp 4 m long, then on along its flat top. -->
<scene fps="30" duration="6">
  <figure height="1.75"/>
  <walk velocity="1.2"/>
  <ground>
    <ramp angle="6" start="2" length="4"/>
  </ground>
  <camera view="side" follow="true"/>
  <image width="320" height="240" background="#ffffff"/>
  <look ground="grid" shadow="true" footprints="true"/>
</scene>
