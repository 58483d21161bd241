/**
 * The app's pages, in nav order. Adding a page is one line here: its path, its nav label (or
 * null to keep it out of the nav, e.g. a page reached by a link) and its element.
 */
import type { ReactElement } from 'react';
import { CalibratePage } from './CalibratePage';
import { CapturePage } from './CapturePage';
import { DemoPage } from './DemoPage';
import { HomePage } from './HomePage';
import { RecordingsPage } from './RecordingsPage';
import { SessionPage } from './SessionPage';
import { SessionsPage } from './SessionsPage';
import { UploadPage } from './UploadPage';

export interface Page {
  path: string;
  label: string | null;
  element: ReactElement;
}

export const PAGES: readonly Page[] = [
  { path: '/', label: 'Home', element: <HomePage /> },
  { path: '/capture', label: 'Capture', element: <CapturePage /> },
  { path: '/upload', label: 'Upload', element: <UploadPage /> },
  { path: '/recordings', label: 'Recordings', element: <RecordingsPage /> },
  { path: '/sessions', label: 'Sessions', element: <SessionsPage /> },
  { path: '/demo', label: 'Demo', element: <DemoPage /> },
  { path: '/s/:token', label: null, element: <SessionPage /> },
  { path: '/s/:token/calibrate', label: null, element: <CalibratePage /> },
];
