"""The methods of Kumar & Gardner (1990): weighted averages of the basic solutions (eqs. 14, 15), the switching
scheme and master–slave, and the μ-weighted average in the force formulation.
"""
