"""One module per team the compiled loop runs whole (CBAA, ACBBA, PI, HIPC, DMCHBA), each a
statement-for-statement twin of its Python class, and :mod:`.common`, what the claim-table
teams share. A team depends only on the layout, the common rules and the bus."""
