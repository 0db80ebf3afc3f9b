"""Function blocks: IEC standard blocks, acquisition, filters, magnetics, CDPR, tracking."""
