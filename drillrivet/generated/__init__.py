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
    'head_table': 'dec65c7e661d402ba6a1f31bb8d067ede48d12799a32a687c4c06df937c87826',
    'headhead_gantry': '8c1058a12c990523f4953c00e3b8844417d1e8e54f91d73d97d1dc3186b7a48f',
    'seed000_gantry': '2480420d546ad6cce8b24e9790653f21b7c98457e69ca7b3eaa650db353c00b3',
    'xyzac_table_table': '5bc22d51d12fcada65a006ea238923a5502f71c00d646184571c5dafa4b29fee',
    'xyzbc_table_table': 'e7b7179a50c6afe8827d99973adbfdc4a606d4d91c8ea519e99a6dd2d99ef005',
}
