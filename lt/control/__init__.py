"""Controllers for the parallel-robot laser tracker (paper section 5).

``lt.control.fuzzy`` holds the Mamdani engine shared by the F-PD and F-SMC controllers;
their rule bases are data in ``conf/ctrl/rules/*.yaml``.
"""
