"""drillrivet.symbolic"""
