<!-- scenes/stairs_up.xml seen in the perspective three-quarter view: the flight drawn as
     a solid (treads, the wall the camera sees; risers face away from this camera), the
     footprints and shadow on the treads. -->
<scene fps="30" duration="7">
  <figure height="1.75"/>
  <walk velocity="1.0"/>
  <ground>
    <stairs riser="0.17" tread="0.28" count="6" start="2.5" direction="up"/>
  </ground>
  <camera view="three-quarter" follow="true"/>
  <image width="320" height="240" background="#ffffff"/>
  <look ground="grid" shadow="true" footprints="true"/>
</scene>
