<figure>
 <joint name="HumanoidRoot" center="0 1 0">
  <joint name="l_hip" center="0.1 0.9 0"/>
  <joint name="l_hip" center="0.1 0.8 0"/>
 </joint>
</figure>
