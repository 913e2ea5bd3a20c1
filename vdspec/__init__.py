"""vdspec: requirements-driven validation of vehicle-dynamics simulation models.

The method follows Kutluay (2012), chapters 3 and 4: a simulation requirements document
declares real events, requirements, standardized test maneuvers, metrics and tolerances; the
measured inputs are replayed through the model under test and every acceptance criterion gets
a verdict (PASS = not invalid, FAIL = invalid).
"""

__version__ = "0.1.0"
