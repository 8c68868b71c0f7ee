<!-- A exaggerated walk: velocity 1.3 m/s, figure 1.75 m tall; the rest follows from the timing laws. -->
<scene fps="30" duration="6">
  <figure height="1.75"/>
  <walk velocity="1.3" pelvic-rotation="10" pelvic-tilt="10" lateral-displacement="0.09"/>
  <camera view="side" follow="true"/>
  <image width="320" height="240" background="#ffffff"/>
</scene>
