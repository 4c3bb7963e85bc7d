# populated by its own issue
