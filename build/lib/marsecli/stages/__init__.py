"""Stage functions: read inputs, call the library, write one artifact. The CLI maps onto these."""
