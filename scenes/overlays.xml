<!-- Every overlay and look option at once: joint markers, checker ground, footprints, whole-path trajectories, label, phase strip and the ankle-speed HUD, custom colours; a fixed camera. -->
<scene fps="30" duration="2">
  <walk velocity="1.4"/>
  <camera view="side" follow="false" target="0 0.85 1.3" scale="110"/>
  <image width="320" height="240" background="#ffffff"/>
  <look body="#b5523b" far-shade="0.6" joints="true" ground="checker" grid="0.25" footprints="true" shadow-opacity="0.5"/>
  <overlay trail="all" phase-window="2" hud="ankle-speed" left-color="#2b6cb0" right-color="#d69e2e" pelvis-color="#553c9a"/>
</scene>
