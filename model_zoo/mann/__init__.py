"""ADHERENT's MANN (Viceconte et al., RA-L 2022): a human-like walking generator for iCub, ``../shared/papers/002_4934dbea298df984.txt``."""
