"""Generated closed-form modules of the shipped robots (GENERATED index - do not edit;
written by `python -m drillrivet.symbolic.families.codegen6r`). Structure key -> ((module, robot, family), ...): robots of
one structure share a derivation; each shipped robot has its own module."""

ROBOT_MODULES = {
    'fe5450b95e11565f': (('irb6640', 'irb6640', 'spherical_two_parallel'), ('kr_quantec', 'kr_quantec', 'spherical_two_parallel')),
    'ce437c9f2468e380': (('ur5', 'ur5', 'three_parallel'),),
}
