<!-- Starting from standing and coming to a stop: the figure stands still for half a
     second, takes two short steps up to 1.3 m/s, walks, and from 10 s on slows over two
     shorter steps, sets its trailing foot beside the other and stands. -->
<scene fps="30" duration="14">
  <figure height="1.75"/>
  <walk velocity="1.3" start="standing" start-at="0.5" stop-at="10"/>
  <camera view="side" follow="true"/>
  <overlay trail="all" label="true" phase-strip="true" hud="knee" phase-window="4"/>
  <look footprints="true"/>
  <image width="480" height="270" background="#ffffff"/>
</scene>
