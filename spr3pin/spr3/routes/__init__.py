"""The 3-SPR's Pinocchio routes: shared result types (``result``), the lumped springs on the URDF model
built once (``lumped``), the component springs (``component``), the in-code oracle (``oracle``) and the
batched entry points (``dispatch``)."""
