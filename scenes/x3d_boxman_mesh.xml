<!-- BoxMan walking with its own geometry: the X3D skin split into rigid per-joint
     pieces, flat-shaded and depth-sorted (seams may open where the skin was blended). -->
<scene fps="30" duration="4">
  <figure src="figures/BoxMan.x3d"/>
  <walk velocity="1.3"/>
  <camera view="three-quarter" follow="true"/>
  <look geometry="mesh"/>
  <image width="320" height="240" background="#ffffff"/>
</scene>
