<scene fps="30" duration="1"><walk/><overlay trail="all" hud="knee"/><look footprints="true"/><image width="64" height="48" background="#f4f1ea80"/></scene>
