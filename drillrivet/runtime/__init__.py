"""The kinematics runtime: generated closed-form modules (committed or cached), branch
enumeration and selection, single and batch solves, numeric forward kinematics.

numpy only: it never imports sympy or the derivation (``drillrivet.symbolic``); a machine
without a module yet is derived by the application layer (``drillrivet.application.api``) first.
"""
