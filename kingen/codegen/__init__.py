"""Code generation: the IR (`ir`), the lowering passes from sympy to the IR (`lower/`, one
per function kind), the printers, and one backend per language and number type
(`backends/`), rendered by jinja2 (`render`) and written all-or-nothing (`emit`)."""
