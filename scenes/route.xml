<!-- Walking along a drawn route (issue #15): from standing, 2.4 m straight on, a left turn on a
     radius of about 2 m, 2.7 m on and a stop at the route's end. Seen from above by a fixed
     camera: the route (grey line), the footprints (the inner foot's steps are shorter) and
     the whole path of the ankles and the pelvis. -->
<scene fps="30" duration="10">
  <walk velocity="1.3" start="standing" start-at="0.3">
    <route tension="0">
      <point x="0" z="0"/>
      <point x="0" z="2.4"/>
      <point x="0.62" z="3.95"/>
      <point x="2.1" z="4.6"/>
      <point x="4.8" z="4.6"/>
    </route>
  </walk>
  <camera view="top" follow="false" target="2.3 0 2.3" scale="72"/>
  <image width="360" height="360" background="#f4f1ea"/>
  <look footprints="true"/>
  <overlay trail="all" label="false" phase-strip="false"/>
</scene>
