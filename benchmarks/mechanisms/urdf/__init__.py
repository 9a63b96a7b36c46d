"""The parts of the spatial mechanisms from URDF models (:mod:`benchmarks.mechanisms.spatial`): a chain as data and
its Pinocchio kinematics and gravity (:mod:`.chains`), inverse kinematics (:mod:`.ik`), the statics of chains of any
length (:mod:`.statics`), and the built-in robots (:mod:`.robots`)."""
