<!-- Orthographic top view of a walk: the grid scrolls under the following camera; ankle and pelvis paths seen from above. -->
<scene fps="30" duration="2">
  <walk velocity="1.3"/>
  <camera view="top" follow="true" scale="120"/>
  <image width="320" height="240" background="#f4f1ea"/>
  <look footprints="true"/>
  <overlay trail="1.5" label="false" phase-strip="false"/>
</scene>
