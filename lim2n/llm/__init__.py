"""Language layer (issue 5): semantic map, function library, validated JSON plans, backends.

Not built yet: this package holds no code until the language-module issue lands.
"""
