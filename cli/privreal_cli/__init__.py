"""The `privreal` command line: a thin Typer layer over the privreal library."""
