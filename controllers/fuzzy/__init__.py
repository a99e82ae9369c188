"""The paper's Mamdani fuzzy controller (section 3.1): rule-base spec, rule files, engine, controller, export to pyfuzzylite."""
