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
    'head_table': 'b546f898e6b0e2ef99313fbc178c43020187f5fcd2b5e67c4fb44b44b6e37b6d',
    'headhead_gantry': '56b0b39060944305ff8149acdc290403f0532b5838f063c3986ff47532ff7bf5',
    'seed000_gantry': '075cb4125d10982f52eead7e8cc038cc812886d83b4ec023ce9ae68754a8f039',
    'xyzac_table_table': '5bc0871e9ec2aeff14fc359ce5757109d5cc2013321b1cf19445ef1c7c95973e',
    'xyzbc_table_table': 'b06eeae360e6794ba0db60801956be0ab7ee3f3caafc05f23183c215abf340e2',
}
