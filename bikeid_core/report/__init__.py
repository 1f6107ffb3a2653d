"""The book's chapters: one module per chapter of tables, numbers and prose values (the notebooks
call these; nothing in the science imports them).
"""
