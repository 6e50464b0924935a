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
    'head_table': 'e68172c92e0682603d21db6c29f36fdc1169df612d507cf87b51f376eb69d8ad',
    'headhead_gantry': '8268116729a1161d75c51ea9e2ba338afa23fd01aee07b511174cd680403afad',
    'seed000_gantry': 'c3a32817af08e1433d86f9a4b74e30cd10854dc4d3c40409df80c07980c92ab2',
    'xyzac_table_table': 'b0e8d1e61a18103de809cb149b3c2cc6276cdb343979502cd98c5c6558a224d9',
    'xyzbc_table_table': '9810a9802cc64de3b92941ab10c1566bebc99c953b9c4ca3af57269046d5a3d1',
}
