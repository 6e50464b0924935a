"""Generated closed-form modules of the shipped robots (GENERATED index - do not edit;
written by `python -m drillrivet.symbolic.families.codegen6r`). Structure key -> ((module, robot, family), ...): robots of
one structure share a derivation; each shipped robot has its own module. Module -> sha256
(the runtime checks a committed module against it before importing it)."""

ROBOT_MODULES = {
    'fe5450b95e11565f': (('irb6640', 'irb6640', 'spherical_two_parallel'), ('kr_quantec', 'kr_quantec', 'spherical_two_parallel')),
    'ce437c9f2468e380': (('ur5', 'ur5', 'three_parallel'),),
}
SHA256 = {
    'irb6640': '5801cdae274ff068608ba98de5ab552c648d6be2184d2b8ce5a2042ea008d487',
    'kr_quantec': '06084fa48e8f7848694418963e83238f29c03441914f8596111dd0ae6b2e4ff9',
    'ur5': 'f1bca4acc0ef5770ebb9b08c40206d409c14d4636a6ef3f7f5c22b44c1cd320b',
}
