"""The 3-SPR parallel mechanism: its parameters (Tables 1-6), kinematics (Eqs. 2-8), component data,
URDF generation, Pinocchio model and spring routes (``routes``). Never imports the paper's closed form
or the FE model: the routes take the machine's data from :mod:`.components`, not the paper's equations."""
