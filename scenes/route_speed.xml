<!-- A route walked at changing speed (issue #15): from standing at 1.3 m/s, 7.5 m straight
     on, slowing to 0.9 m/s from 6.5 s for a left turn on a radius of about 2 m, back up to
     1.3 m/s from 12 s on the last straight, and a stop at the route's end. Seen from above
     by a fixed camera: the route, the footprints (shorter steps through the slow turn) and
     the ankles' and pelvis's paths. -->
<scene fps="30" duration="23">
  <walk velocity="1.3" start="standing" start-at="0.3">
    <speed t="6.5" velocity="0.9"/>
    <speed t="12" velocity="1.3"/>
    <route tension="0">
      <point x="0" z="0"/>
      <point x="0" z="2.7"/>
      <point x="0" z="5.4"/>
      <point x="0" z="8.1"/>
      <point x="0.62" z="9.65"/>
      <point x="2.1" z="10.3"/>
      <point x="4.8" z="10.3"/>
      <point x="7.5" z="10.3"/>
      <point x="10.2" z="10.3"/>
      <point x="12.9" z="10.3"/>
    </route>
  </walk>
  <camera view="top" follow="false" target="6.45 0 5.15" scale="32"/>
  <image width="480" height="480" background="#f4f1ea"/>
  <look footprints="true"/>
  <overlay trail="all" label="false" phase-strip="false"/>
</scene>
