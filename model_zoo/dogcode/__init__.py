"""Dog Code (human -> quadruped through a shared FSQ codebook): ``../shared/papers/000_694afb28687ec8bb.txt``."""
