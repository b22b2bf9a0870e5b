"""mcsweep for Python: the helper a trainer of one's own uses to be swept (mcsweep.trainer)."""
