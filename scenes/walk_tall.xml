<!-- A tall walk: velocity 1.4 m/s, figure 1.95 m tall; the rest follows from the timing laws. -->
<scene fps="30" duration="6">
  <figure height="1.95"/>
  <walk velocity="1.4"/>
  <camera view="side" follow="true"/>
  <image width="320" height="240" background="#ffffff"/>
</scene>
