<!-- An X3D H-Anim humanoid walking: the H-Anim 200x LOA3 default joint centres (94 joints). -->
<scene fps="30" duration="4">
  <figure src="figures/HAnim1SpecificationLOA3Invisible.x3d"/>
  <walk velocity="1.3"/>
  <camera view="side" follow="true"/>
  <image width="320" height="240" background="#ffffff"/>
</scene>
