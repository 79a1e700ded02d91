"""The 3-SPR in Meshcat (``scene``, on :mod:`spr3pin.closedloop.scene`) and the headless-browser helper."""
