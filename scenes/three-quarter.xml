<!-- Perspective three-quarter view, following, grid ground fading towards its rim. -->
<scene fps="30" duration="2">
  <walk velocity="1.3"/>
  <camera view="three-quarter" follow="true" fov="40"/>
  <image width="320" height="240" background="#f4f1ea"/>
  <look footprints="true"/>
</scene>
