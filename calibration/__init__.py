"""drillrivet.calibration"""
