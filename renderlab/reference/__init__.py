"""Mitsuba ground truth: conversion, the textbook BSDF and integrator, the reference cache.

Importing this package does not import Mitsuba: rendering happens in worker processes
(``render.py``), which select the variant (``variant.py``) before importing it.
"""

from renderlab.reference.cache import (
    CONVENTIONS_VERSION,
    ReferenceImages,
    ReferenceResult,
    load_reference,
    make_reference,
    reference_hash,
)
from renderlab.reference.render import render_job
from renderlab.reference.variant import probe_llvm, resolve_variant

__all__ = ["make_reference", "load_reference", "reference_hash", "render_job",
           "ReferenceResult", "ReferenceImages", "CONVENTIONS_VERSION", "probe_llvm",
           "resolve_variant"]
