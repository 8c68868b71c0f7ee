<!-- A scene driven entirely by explicit curves (paper §4.1), no <walk>: the pelvis
     follows a path with a slight dip, each ankle steps along its own path (left first,
     then right), the spine, head and arms are keyframed. Every path is timed by a
     velocity curve whose area is the path's length. -->
<scene fps="30" duration="2">
  <figure height="1.75"/>
  <path joint="HumanoidRoot">
    <point x="0" y="0.8238" z="0.0277"/>
    <point x="0" y="0.7700" z="0.2277"/>
    <point x="0" y="0.8238" z="0.4277"/>
    <velocity><key t="0" v="0"/><key t="0.5" v="0.27733167"/><key t="1.5" v="0.27733167"/><key t="2" v="0"/></velocity>
  </path>
  <path joint="l_ankle" tension="0.2" start="0.1">
    <point x="0.1101" y="0.0656" z="-0.0736"/>
    <point x="0.1101" y="0.1600" z="0.1264"/>
    <point x="0.1101" y="0.0656" z="0.3264"/>
    <velocity><key t="0" v="0"/><key t="0.4" v="1.11402723"/><key t="0.8" v="0"/></velocity>
  </path>
  <path joint="r_ankle" tension="0.2" start="1.0">
    <point x="-0.1101" y="0.0656" z="-0.0736"/>
    <point x="-0.1101" y="0.1600" z="0.1264"/>
    <point x="-0.1101" y="0.0656" z="0.3264"/>
    <velocity><key t="0" v="0"/><key t="0.4" v="1.11402723"/><key t="0.8" v="0"/></velocity>
  </path>
  <keyframes joint="vl5"><key t="0" ry="0"/><key t="0.9" ry="-5"/><key t="1.9" ry="5"/></keyframes>
  <keyframes joint="skullbase"><key t="0" ry="0"/><key t="0.9" ry="5"/><key t="1.9" ry="-5"/></keyframes>
  <keyframes joint="l_shoulder"><key t="0" rx="0" rz="4"/><key t="0.9" rx="12" rz="4"/><key t="1.9" rx="-14" rz="4"/></keyframes>
  <keyframes joint="r_shoulder"><key t="0" rx="0" rz="-4"/><key t="0.9" rx="-14" rz="-4"/><key t="1.9" rx="12" rz="-4"/></keyframes>
  <keyframes joint="l_elbow"><key t="0" rx="-10"/><key t="0.9" rx="-8"/><key t="1.9" rx="-25"/></keyframes>
  <keyframes joint="r_elbow"><key t="0" rx="-10"/><key t="0.9" rx="-25"/><key t="1.9" rx="-8"/></keyframes>
  <camera view="side" follow="true"/>
  <image width="320" height="240" background="#ffffff"/>
</scene>
