"""Robot models and the retargeting onto them: iCub (``icub``, ``icub_retarget``) and the Unitree quadrupeds
AlienGo, A1 and Go1 (``quadruped``, ``quadruped_retarget``), all on pinocchio."""
