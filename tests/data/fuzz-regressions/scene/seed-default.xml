<scene fps="30" duration="10">
  <figure height="1.75"/>
  <walk velocity="1.3"/>
  <camera view="side" follow="true"/>
  <image width="640" height="480" background="#f4f1ea"/>
</scene>
