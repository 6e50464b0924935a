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
    'head_table': 'b09d1939258b337b8200ede37edaa426275426d78090e6294a74791cd2e4f250',
    'headhead_gantry': '07f4bea2476964c244c00c82ab35d93732b437018e624673f963ac59040b2060',
    'seed000_gantry': 'db332f0d40d9abaa26e287e1b27cc86f76292d76abc075bfaec4f96d7d6c9627',
    'xyzac_table_table': '9719a62edc9ce96637ad8dc3a616e27a9cf72d6be361fed923e7291b3c52661c',
    'xyzbc_table_table': '2c8aeb56cc404f7a28710974f403d33fb3095a8315f0501287635daf1d9b77fa',
}
