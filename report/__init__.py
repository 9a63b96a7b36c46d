"""HTML report renderer: reads saved runs, never the code that made them."""
