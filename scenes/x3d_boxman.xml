<!-- An X3D H-Anim humanoid walking: BoxMan (Web3D archive, LOA1 without sacroiliac, skinned mesh drawn as capsules). -->
<scene fps="30" duration="4">
  <figure src="figures/BoxMan.x3d"/>
  <walk velocity="1.3"/>
  <camera view="side" follow="true"/>
  <image width="320" height="240" background="#ffffff"/>
</scene>
