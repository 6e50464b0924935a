"""Generated closed-form modules of the shipped machines (GENERATED index - do not edit;
written by `python -m drillrivet.symbolic.codegen`). Structure key -> (module, machine); module -> sha256."""

MODULES = {
    'da08c29904d781c3': ('head_table', 'head-table'),
    '79ad9e361b4f6a09': ('headhead_gantry', 'headhead-gantry'),
    '56169f5aaf762158': ('seed000_gantry', 'seed000-gantry'),
    '210d130914d0dde8': ('xyzac_table_table', 'xyzac-table-table'),
    '05aefa83a82f97ea': ('xyzbc_table_table', 'xyzbc-table-table'),
}
SHA256 = {
    'head_table': '3a99a437f67efb65d1fd8c8d75de461f853559d3e944458483d41f21a5a9c927',
    'headhead_gantry': '6b6f79282bbfd47ad1cb1c8161aa844adab20619d3f102cdb4bc67c037e617af',
    'seed000_gantry': '9ecc7f0bcf875384a7c3b0853d617a411547f9fd341428b6826a27e8891acc74',
    'xyzac_table_table': '81ce818d7678400947895e36cedee39eff0beee9b0542d7f1e448d4450b42224',
    'xyzbc_table_table': 'f29d82fa6b661dfd6ed30273db0159716aa791bff8c1124722aed26f33c16ef0',
}
