"""The ``ddlc lsp`` language server: lawset diagnostics, navigation, formatting and reasoning in an
editor, over the Language Server Protocol (pygls; the optional extra ``ddlc[lsp]``).

:mod:`ddlc.lsp.index` analyses open buffers with the project's own front end
(:func:`ddlc.lang.lawset.analyse`) and indexes what is where; :mod:`ddlc.lsp.features` answers
the requests from that index; :mod:`ddlc.lsp.server` is the pygls wiring.  Only the server module
imports pygls, and only ``ddlc lsp`` imports it.
"""
