"""Tooling outside the runtime (installed as ``ppsfda_tools``): the benchmarks, the sweep
of random and hard mechanisms, and the paper-reproduction report.  Tools may import the
runtime (``ppsfda_fast``) and the derivation (``ppsfda_derive``, from ``derive/``); the runtime imports neither."""
