"""Generated closed-form modules of the shipped robots (GENERATED index - do not edit;
written by `python -m drillrivet.symbolic.families.codegen6r`). Structure key -> ((module, robot, family), ...): robots of
one structure share a derivation; each shipped robot has its own module. Module -> sha256
(the runtime checks a committed module against it before importing it)."""

ROBOT_MODULES = {
    'fe5450b95e11565f': (('irb6640', 'irb6640', 'spherical_two_parallel'), ('kr_quantec', 'kr_quantec', 'spherical_two_parallel')),
    'ce437c9f2468e380': (('ur5', 'ur5', 'three_parallel'),),
}
SHA256 = {
    'irb6640': '42fb86de5f66839ae80ee1fea21972f38efc5637da4cc3059f798c24d6302e29',
    'kr_quantec': '9cb55ff8d6daebcdbec8fddc4fde1d41c0de8e13c98f9df1724de40fcd59a271',
    'ur5': '4fb29f3e9490a0641053e5c8aaecd13dfdbcffacca837abba8dff7a006c24288',
}
