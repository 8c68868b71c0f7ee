<!-- Orthographic front view, following camera, grid ground, shadows. -->
<scene fps="30" duration="2">
  <walk velocity="1.3"/>
  <camera view="front" follow="true"/>
  <image width="320" height="240" background="#f4f1ea"/>
</scene>
