<!-- Low-level motion control (paper §4.1): the standing figure reaches forward with its
     right hand along a Cardinal path, timed by a piecewise-linear velocity curve (ease in,
     ease out) that starts at t = 0.25 s; the arm follows by IK and the head nods by
     keyframes. Seen from the right side, so the right arm is in front. -->
<scene fps="30" duration="2">
  <figure height="1.75"/>
  <path joint="r_wrist" tension="0" start="0.25">
    <point x="-0.1984" y="0.8661" z="-0.0583"/>
    <point x="-0.2300" y="1.0000" z="0.2200"/>
    <point x="-0.2000" y="1.2200" z="0.3800"/>
    <velocity><key t="0" v="0"/><key t="0.75" v="0.78234403"/><key t="1.5" v="0"/></velocity>
  </path>
  <keyframes joint="skullbase"><key t="0" rx="0"/><key t="1.75" rx="12" ry="-8"/></keyframes>
  <camera view="side" follow="false"/>
  <image width="320" height="240" background="#ffffff"/>
</scene>
