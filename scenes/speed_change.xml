<!-- Speed changes within a walk: from standing at 0.5 s up to 1.3 m/s, down to 0.8 m/s
     from 8 s, up to 1.6 m/s from 15 s, and a stop from 24 s. Each change takes two
     steps, the gait laws giving the step length and frequency of every steady stretch. -->
<scene fps="30" duration="28">
  <figure height="1.75"/>
  <walk velocity="1.3" start="standing" start-at="0.5" stop-at="24">
    <speed t="8" velocity="0.8"/>
    <speed t="15" velocity="1.6"/>
  </walk>
  <camera view="side" follow="true"/>
  <overlay trail="all" label="true" phase-strip="true" hud="knee" phase-window="4"/>
  <look footprints="true"/>
  <image width="480" height="270" background="#ffffff"/>
</scene>
