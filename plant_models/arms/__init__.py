"""Serial arms as data (:class:`ArmDescription`), from a URDF file (:func:`read_urdf`) or the Elfin3's data."""
