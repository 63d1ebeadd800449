"""The evaluation suites, one module each, registered in ``eval.registry``."""
