/**
 * The document a page edits, with autosave (If-Match; a conflict is shown, never overwritten):
 * the same for the session page and the calibration wizard. `change` takes a new document (the
 * pure edits of session/document.ts make one); a view link never saves.
 */
import { useCallback, useEffect, useRef, useState } from 'react';
import type { LoadedSession } from '../api/client';
import { Autosaver, type SaveState } from '../session/Autosaver';
import type { SessionDoc } from '../session/document';

export interface SessionDocumentState {
  doc: SessionDoc | null;
  /** The latest document, for callbacks that outlive a render. */
  docRef: { readonly current: SessionDoc | null };
  save: { state: SaveState; message: string };
  change: (next: SessionDoc) => void;
  /** Saves what is pending now (and waits for it). */
  flush: () => Promise<void>;
}

export function useSessionDocument(
  token: string,
  session: LoadedSession | null,
  initial: (doc: SessionDoc) => SessionDoc = (d) => d,
): SessionDocumentState {
  const [doc, setDoc] = useState<SessionDoc | null>(null);
  const [save, setSave] = useState<{ state: SaveState; message: string }>({
    state: 'saved',
    message: '',
  });
  const docRef = useRef<SessionDoc | null>(null);
  const saver = useRef<Autosaver | null>(null);
  const initialRef = useRef(initial);

  useEffect(() => {
    if (!session) return;
    const d = initialRef.current(session.document);
    docRef.current = d;
    setDoc(d);
    if (session.access !== 'edit') return;
    const s = new Autosaver(token, session.etag, (state, message) => setSave({ state, message }));
    saver.current = s;
    const flush = () => void s.flush();
    window.addEventListener('pagehide', flush);
    return () => {
      window.removeEventListener('pagehide', flush);
      void s.flush();
      s.dispose();
      saver.current = null;
    };
  }, [token, session]);

  const change = useCallback((next: SessionDoc) => {
    docRef.current = next;
    setDoc(next);
    saver.current?.change(next);
  }, []);

  const flush = useCallback(async () => {
    await saver.current?.flush();
  }, []);

  return { doc, docRef, save, change, flush };
}
