"""drillrivet.models"""
