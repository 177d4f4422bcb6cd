"""Verification support for stirsph: exact solutions of the cases V1-V8 (``exact``) and the
Ghia, Ghia & Shin (1982) lid-driven-cavity table (``ghia1982``)."""
