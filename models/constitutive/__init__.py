"""Phase kinetics and constitutive laws, one law per module."""
