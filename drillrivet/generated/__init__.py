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
    'head_table': '7daae9ad636efd6e0a62eb47df3f5544c8da3799c0a1d6a6da6e0a042e880871',
    'headhead_gantry': 'a34ad453ead4fbbbc9cd83b6dc2208c685b3eac62c940c28315af6a825bd337e',
    'seed000_gantry': '13b472c56f971f0962bd60869d69f4cf3b5e9ff5351ee8ca28ad632f1e1ca90e',
    'xyzac_table_table': 'fd3b6cfefa6219ce7181ba8c1c0f65e635f8f21f1b553b42bd03c6c81bd08c83',
    'xyzbc_table_table': '2efb015a8fc21e4d9ada76838ddb7945c69501306adac7c730a883ebc1a6bd55',
}
