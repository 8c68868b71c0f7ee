<!-- Turning on the spot (issue #15): the figure stands, turns round to its left in four
     steps (the planted foot fixed each time), walks off the other way from 3.3 s, stops
     from 7 s and turns a quarter to its right. Seen in the three-quarter view. -->
<scene fps="30" duration="12">
  <walk velocity="1.3" start="standing" start-at="3.3" stop-at="7">
    <turn t="0.4" angle="180"/>
    <turn t="9.8" angle="-90"/>
  </walk>
  <camera view="three-quarter" follow="true"/>
  <image width="320" height="240" background="#f4f1ea"/>
  <look footprints="true"/>
  <overlay trail="1.5" label="false" phase-strip="false"/>
</scene>
