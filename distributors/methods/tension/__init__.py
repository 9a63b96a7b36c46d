"""The cable-robot field's tension distributions: the closed forms, the barycentre and the centres of the
feasible set.
"""
