"""Reports: figures and self-contained HTML pages of fit results; they only draw and write."""
