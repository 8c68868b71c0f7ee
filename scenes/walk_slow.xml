<!-- A slow walk: velocity 0.9 m/s, figure 1.75 m tall; the rest follows from the timing laws. -->
<scene fps="30" duration="6">
  <figure height="1.75"/>
  <walk velocity="0.9"/>
  <camera view="side" follow="true"/>
  <image width="320" height="240" background="#ffffff"/>
</scene>
