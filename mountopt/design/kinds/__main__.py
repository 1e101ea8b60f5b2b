"""``python -m mountopt.design.kinds``: print the tables of docs/optimize.md from the registry."""

from . import constraint_table, objective_table

print("### Constraints\n")
print(constraint_table())
print("\n### Objectives\n")
print(objective_table())
