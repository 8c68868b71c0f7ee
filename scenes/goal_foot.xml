<!-- Goal-directed motion of the leg (paper §5, Fig. 3b): the standing figure lifts its
     left foot and places it on a raised point in front (a 0.2 m step). Two goals in a
     row: the second starts where the first arrives. Each moves the ankle in a straight
     line, eased in and out; the leg follows by IK, the foot stays level. -->
<scene fps="30" duration="2">
  <figure height="1.75"/>
  <goal joint="l_ankle" start="0.2" t="0.8" x="0.1101" y="0.36" z="0.12"/>
  <goal joint="l_ankle" t="1.5" x="0.1101" y="0.2656" z="0.34"/>
  <camera view="side" follow="false"/>
  <image width="320" height="240" background="#ffffff"/>
</scene>
