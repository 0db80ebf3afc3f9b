(* FB_MemRingBuffer (Beckhoff Infosys, Tc2_Utilities, FB_MemRingBuffer): a FIFO of data
   records of varying length in the caller's buffer (pBuffer, cbBuffer). Each record is
   held as its length (4 bytes) and its bytes, wrapping at the end of the buffer.
   TwinCAT's A_AddTail, A_GetHead, A_RemoveHead and A_Reset are actions; here they are
   methods with the same inputs, so rb.A_AddTail(pWrite := ..., cbWrite := ...,
   pBuffer := ..., cbBuffer := ...) reads as in TwinCAT, and a call without arguments
   (rb.A_AddTail()) takes the block's inputs as set before. *)
FUNCTION_BLOCK FB_MemRingBuffer
VAR_INPUT
    pWrite : POINTER TO BYTE;
    cbWrite : UDINT;
    pRead : POINTER TO BYTE;
    cbRead : UDINT;
    pBuffer : POINTER TO BYTE;
    cbBuffer : UDINT;
END_VAR
VAR_OUTPUT
    bOk : BOOL; (* TRUE: the record was written / read *)
    nCount : UDINT; (* records in the buffer *)
    cbSize : UDINT; (* bytes of the buffer in use *)
    cbReturn : UDINT; (* bytes of the record read *)
END_VAR
VAR
    nHead : UDINT; (* offset of the oldest record *)
    nTail : UDINT; (* offset where the next record goes *)
END_VAR

METHOD PRIVATE CopyIn
VAR_INPUT
    pSrc : POINTER TO BYTE;
    n : UDINT;
END_VAR
VAR
    first : UDINT;
END_VAR
first := MIN(n, THIS^.cbBuffer - nTail);
MEMCPY(THIS^.pBuffer + nTail, pSrc, first);
IF n > first THEN
    MEMCPY(THIS^.pBuffer, pSrc + first, n - first);
END_IF
nTail := (nTail + n) MOD THIS^.cbBuffer;
END_METHOD

METHOD PRIVATE CopyOut
VAR_INPUT
    pDst : POINTER TO BYTE;
    n : UDINT;
    nAt : UDINT;
END_VAR
VAR
    first : UDINT;
END_VAR
first := MIN(n, THIS^.cbBuffer - nAt);
MEMCPY(pDst, THIS^.pBuffer + nAt, first);
IF n > first THEN
    MEMCPY(pDst + first, THIS^.pBuffer, n - first);
END_IF
END_METHOD

METHOD A_AddTail
VAR_INPUT
    pWrite : POINTER TO BYTE;
    cbWrite : UDINT;
    pBuffer : POINTER TO BYTE;
    cbBuffer : UDINT;
END_VAR
VAR
    len : UDINT;
END_VAR
IF pWrite <> 0 THEN
    THIS^.pWrite := pWrite;
    THIS^.cbWrite := cbWrite;
    THIS^.pBuffer := pBuffer;
    THIS^.cbBuffer := cbBuffer;
END_IF
len := THIS^.cbWrite;
bOk := THIS^.pBuffer <> 0 AND THIS^.pWrite <> 0 AND cbSize + len + 4 <= THIS^.cbBuffer;
IF bOk THEN
    CopyIn(ADR(len), 4);
    CopyIn(THIS^.pWrite, len);
    cbSize := cbSize + len + 4;
    nCount := nCount + 1;
END_IF
END_METHOD

METHOD A_GetHead
VAR_INPUT
    pRead : POINTER TO BYTE;
    cbRead : UDINT;
    pBuffer : POINTER TO BYTE;
    cbBuffer : UDINT;
END_VAR
VAR
    len : UDINT;
END_VAR
IF pRead <> 0 THEN
    THIS^.pRead := pRead;
    THIS^.cbRead := cbRead;
    THIS^.pBuffer := pBuffer;
    THIS^.cbBuffer := cbBuffer;
END_IF
cbReturn := 0;
bOk := nCount > 0 AND THIS^.pRead <> 0;
IF bOk THEN
    CopyOut(ADR(len), 4, nHead);
    bOk := len <= THIS^.cbRead;
    IF bOk THEN
        CopyOut(THIS^.pRead, len, (nHead + 4) MOD THIS^.cbBuffer);
        cbReturn := len;
    END_IF
END_IF
END_METHOD

METHOD A_RemoveHead
VAR_INPUT
    pRead : POINTER TO BYTE;
    cbRead : UDINT;
    pBuffer : POINTER TO BYTE;
    cbBuffer : UDINT;
END_VAR
A_GetHead(pRead := pRead, cbRead := cbRead, pBuffer := pBuffer, cbBuffer := cbBuffer);
IF bOk THEN
    nHead := (nHead + cbReturn + 4) MOD THIS^.cbBuffer;
    cbSize := cbSize - cbReturn - 4;
    nCount := nCount - 1;
END_IF
END_METHOD

METHOD A_Reset
nHead := 0;
nTail := 0;
cbSize := 0;
nCount := 0;
cbReturn := 0;
bOk := TRUE;
END_METHOD
END_FUNCTION_BLOCK
