"""Reports: figures and self-contained HTML pages of a fit and of a batch; they only draw and
render (to strings). Their input is reports.document; no other package of the project is used."""
