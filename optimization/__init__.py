"""drillrivet.optimization"""
