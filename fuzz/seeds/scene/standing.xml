<!-- The built-in figure standing in its rest pose at the origin, facing +Z. -->
<scene fps="30" duration="1">
  <figure height="1.75"/>
  <camera view="side" follow="false"/>
  <image width="320" height="240" background="#ffffff"/>
</scene>
