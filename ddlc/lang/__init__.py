"""The lawset language: AST, parser, printer, diagnostics, checks, grounding, the ground theory, loading."""
